# ltd_optimize: the pure manipulation optimiser (docs/optimize.md): the genetic
# algorithm over 16-bit chromosomes, the brake-release cycle driving policy and
# its objective, the decoupled multi-cycle scene optimisation. No I/O.
file(GLOB LTD_OPTIMIZE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(ltd_optimize STATIC ${LTD_OPTIMIZE_SOURCES})
target_include_directories(ltd_optimize PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(ltd_optimize PUBLIC ltd_engine ltd_analysis ltd_util Threads::Threads)

