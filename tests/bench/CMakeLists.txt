find_package(benchmark REQUIRED)
add_executable(bench_core bench_core.cpp)
target_link_libraries(bench_core PRIVATE akfilc_core benchmark::benchmark akfilc_warnings)
# A smoke run in ctest so that the benchmarks keep building and running; the numbers come from
# running bench_core by hand (see docs/testing.md, "Benchmarks"), not from ctest.
add_test(NAME bench_core_smoke
         COMMAND bench_core --benchmark_filter=BM_ParameterFilterStep|BM_IlcUpdate/riccati/200
                 --benchmark_min_time=0.01)
set_tests_properties(bench_core_smoke PROPERTIES LABELS bench)
