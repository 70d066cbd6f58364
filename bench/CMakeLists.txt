# Benchmarks (not tests): run bench/run.sh, which builds these and the peers.
add_executable(bench_io bench_io.c)
set_target_properties(bench_io PROPERTIES BUILD_RPATH "${PROJECT_BINARY_DIR}/lib")
target_link_libraries(bench_io PRIVATE texkit_io_static m) # internals: OpenImageIO's reader beside ours
target_compile_options(bench_io PRIVATE -Wno-unused-function) # stb_image's
add_executable(bench_bump bench_bump.c)
target_link_libraries(bench_bump PRIVATE texkit::texkit)
add_executable(bench_env bench_env.c)
target_link_libraries(bench_env PRIVATE texkit::texkit)
add_executable(bench_mip bench_mip.c bench_lut.c)
target_link_libraries(bench_mip PRIVATE texkit_io_static m) # internals: the SIMD level
# the reference loop as issue 13 measured it: plain C, -O3 -march=native
set_source_files_properties(bench_lut.c PROPERTIES COMPILE_OPTIONS "-O3;-march=native")
if(EXISTS /usr/include/stb/stb_image_resize.h)
  add_executable(bench_stb bench_stb.c)
  target_link_libraries(bench_stb PRIVATE texkit::texkit m)
  target_compile_options(bench_stb PRIVATE -w)
endif()
add_executable(bench_raster2 bench_raster2.c) # part 2's maps: their cost
target_link_libraries(bench_raster2 PRIVATE texkit::texkit m)
target_compile_options(bench_raster2 PRIVATE -Wno-unused-function) # bench_util.h
add_executable(bench_raster bench_raster.c)
target_link_libraries(bench_raster PRIVATE texkit::texkit m)
pkg_check_modules(OSMESA_BENCH IMPORTED_TARGET osmesa)
if(OSMESA_BENCH_FOUND) # the peer: Mesa's llvmpipe and softpipe
  target_link_libraries(bench_raster PRIVATE PkgConfig::OSMESA_BENCH)
  target_compile_definitions(bench_raster PRIVATE TK_BENCH_OSMESA=1)
endif()
target_compile_options(bench_raster PRIVATE -Wno-unused-function) # bench_util.h
add_executable(bench_uv bench_uv.c)
target_link_libraries(bench_uv PRIVATE texkit::texkit)
target_compile_options(bench_uv PRIVATE -Wno-unused-function) # bench_util.h helpers it does not use
