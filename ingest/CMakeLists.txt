# ltd_ingest: LKJ text-export parser (pure) and the pipeline that appends
# parsed files to the event store. .xls sheets are read with Debian's libfreexl.
pkg_check_modules(FREEXL REQUIRED IMPORTED_TARGET freexl)
file(GLOB LTD_INGEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ltd_ingest STATIC ${LTD_INGEST_SOURCES})
target_include_directories(ltd_ingest PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(ltd_ingest PUBLIC ltd_store ltd_engine nlohmann_json::nlohmann_json
                      PRIVATE PkgConfig::FREEXL)
