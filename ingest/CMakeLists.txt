# ltd_ingest: the LKJ export parser and the on-board binary-record decoder, pure:
# bytes in, TripHeader / RecordRow (engine/analysis/trip_record.h) out. It links
# no store, no SQLite, no OpenSSL and no analysis; the pipeline into the store is
# service/ingest/ (ltd_ingest_pipeline). .xls sheets are read with Debian's libfreexl.
pkg_check_modules(FREEXL REQUIRED IMPORTED_TARGET freexl)
file(GLOB LTD_INGEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ltd_ingest STATIC ${LTD_INGEST_SOURCES})
target_include_directories(ltd_ingest PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(ltd_ingest PUBLIC ltd_util ltd_embedded nlohmann_json::nlohmann_json
                      PRIVATE PkgConfig::FREEXL Threads::Threads)
