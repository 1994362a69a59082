# ltd_util: the leaf every stage may include (README "Layout"): small pure helpers
# written once (the calendar, ...). Includes nothing else of the repository.
add_library(ltd_util INTERFACE)
target_include_directories(ltd_util INTERFACE ${CMAKE_SOURCE_DIR})
