# The daemon's learned state on disk (versioned binary file, atomic replace, CRC-32 from zlib).
# Knows no mathematics: the core's components hand it named arrays of doubles.
find_package(ZLIB REQUIRED)
add_library(akfilc_persistence STATIC state_file.cpp state_format.cpp)
add_library(akfilc::persistence ALIAS akfilc_persistence)
target_include_directories(akfilc_persistence PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(akfilc_persistence PRIVATE ZLIB::ZLIB akfilc_warnings)
