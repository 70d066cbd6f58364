# Benchmarks (not tests): run bench/run.sh, which builds these and the peers.
add_executable(bench_io bench_io.c)
target_link_libraries(bench_io PRIVATE texkit::texkit)
add_executable(bench_mip bench_mip.c)
target_link_libraries(bench_mip PRIVATE texkit::texkit)
