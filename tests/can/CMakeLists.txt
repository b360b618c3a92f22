# Unit tests of the CAN layer: no CAN interface needed (the in-memory bus stands in), and the
# SocketCAN error path, which must hold on kernels without AF_CAN too.
add_executable(akfilc_can_tests
  frame_test.cpp
  canopen_test.cpp
  sdo_test.cpp
  cia402_test.cpp
  in_memory_bus_test.cpp
  socketcan_missing_test.cpp
)
target_link_libraries(akfilc_can_tests PRIVATE akfilc::can GTest::gtest_main akfilc_warnings)
gtest_discover_tests(akfilc_can_tests DISCOVERY_TIMEOUT 60)

# SocketCAN on a real vcan0/vcan1: label vcan, run through tools/vcan-vm (which uses the host's
# vcan when the kernel has one, a qemu VM of Debian's kernel otherwise).
add_executable(akfilc_can_vcan_tests socketcan_vcan_test.cpp)
target_link_libraries(akfilc_can_vcan_tests PRIVATE akfilc::can GTest::gtest_main akfilc_warnings)
gtest_discover_tests(akfilc_can_vcan_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS vcan)
