# akfilc_can: CAN frames, the bus interface and its backends (SocketCAN, in-process), and the
# CANopen CiA 301/402 drive protocol. Knows no mathematics; the protocol knows no sockets.
add_library(akfilc_can STATIC
  frame.cpp
  bus.cpp
  in_memory_bus.cpp
  socketcan_bus.cpp
  canopen.cpp
  sdo.cpp
  sdo_abort.cpp
  cia402.cpp
)
add_library(akfilc::can ALIAS akfilc_can)
target_include_directories(akfilc_can PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/../../include> $<INSTALL_INTERFACE:include>)
target_compile_features(akfilc_can PUBLIC cxx_std_20)
target_link_libraries(akfilc_can PUBLIC Threads::Threads PRIVATE akfilc_warnings)
