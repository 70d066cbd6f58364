# One CTest per TEST(name) case, read from the source so the list cannot
# drift from the code.
function(tk_unit_test exe)
  add_executable(${exe} unit/${exe}.c)
  target_link_libraries(${exe} PRIVATE ${ARGN} m)
  # the static archives hold the internals the tests check; the OpenImageIO
  # module is then found through this path
  set_target_properties(${exe} PROPERTIES BUILD_RPATH "${PROJECT_BINARY_DIR}/lib")
  target_include_directories(${exe} PRIVATE unit ${PROJECT_SOURCE_DIR}/lib/core ${PROJECT_SOURCE_DIR}/lib/io)
  # re-read the cases whenever the source changes
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS unit/${exe}.c)
  file(STRINGS unit/${exe}.c lines REGEX "^TEST\\(")
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "^TEST\\(([a-z0-9_]+)\\).*" "\\1" name "${line}")
    add_test(NAME ${exe}.${name} COMMAND ${exe} ${name})
    set_tests_properties(${exe}.${name} PROPERTIES SKIP_RETURN_CODE 77
      ENVIRONMENT "TK_SHARED_DATA=${TEXKIT_SHARED_DATA};TK_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;${TK_SANITIZER_ENV}")
  endforeach()
endfunction()

file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
# under the sanitizers: stop at the first UB report, full stacks for leaks,
# and the suppressions for leaks inside the wrapped libraries
# (intercept_tls_get_addr=0: LeakSanitizer's tracking of dynamic TLS, GCC 12's
# libasan on glibc 2.36, read a garbage DTV entry of the dlopened OpenImageIO
# module's libraries and its tracer crashed at exit, "Tracer caught signal
# 11", in some texconv runs; without it those blocks are not scanned, which
# can only add leak reports, never hide one)
set(TK_SANITIZER_ENV
  "UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1"
  "ASAN_OPTIONS=fast_unwind_on_malloc=0:detect_leaks=1:intercept_tls_get_addr=0"
  "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
tk_unit_test(test_core texkit_core_static)
tk_unit_test(test_mesh texkit_io_static)
# the OpenMesh bridge is the reference the C adjacency and normals are tested against
target_include_directories(test_mesh PRIVATE ${PROJECT_SOURCE_DIR}/lib/mesh ${PROJECT_SOURCE_DIR}/lib/io ${PROJECT_SOURCE_DIR}/lib/io/mesh ${PROJECT_SOURCE_DIR}/lib/io/bridge)
tk_unit_test(test_io texkit_io_static)
# which bridges the build has, for the test that they answer
target_compile_definitions(test_io PRIVATE TK_BUILT_OIIO=$<BOOL:${TEXKIT_WITH_OIIO}>
  TK_BUILT_OCIO=$<BOOL:${TEXKIT_WITH_OCIO}> TK_BUILT_OPENMESH=$<BOOL:${TEXKIT_WITH_OPENMESH}>
  TK_BUILT_OPENEXR=$<BOOL:${TEXKIT_WITH_OPENEXR}>)
tk_unit_test(test_png texkit_io_static)
tk_unit_test(test_shared texkit_io_static)
# temporary outputs and input checks of texkit_io (its internal header)
find_package(Threads REQUIRED)
tk_unit_test(test_files texkit_io_static Threads::Threads)
target_include_directories(test_files PRIVATE ${PROJECT_SOURCE_DIR}/lib/io)

# the parsers we wrote, replayed over real files (libFuzzer builds: scripts/fuzz.sh)
foreach(target obj mtl)
  add_executable(fuzz_${target}_replay fuzz/fuzz_${target}.c fuzz/driver.c)
  target_link_libraries(fuzz_${target}_replay PRIVATE texkit_io_static)
  target_include_directories(fuzz_${target}_replay PRIVATE ${PROJECT_SOURCE_DIR}/lib/io ${PROJECT_SOURCE_DIR}/lib/io/mesh ${PROJECT_SOURCE_DIR}/lib/io/codec ${PROJECT_SOURCE_DIR}/lib/core)
endforeach()
# the OFF/PLY checks that run before OpenMesh (offply.c)
add_executable(fuzz_offply_replay fuzz/fuzz_offply.c fuzz/driver.c)
target_link_libraries(fuzz_offply_replay PRIVATE texkit_io_static)
target_include_directories(fuzz_offply_replay PRIVATE ${PROJECT_SOURCE_DIR}/lib/io ${PROJECT_SOURCE_DIR}/lib/io/mesh ${PROJECT_SOURCE_DIR}/lib/core)
file(GLOB kept_offply ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/offply/* ${TEXKIT_SHARED_DATA}/mesh/*.off)
add_test(NAME fuzz.offply_replay COMMAND fuzz_offply_replay ${kept_offply})
set_tests_properties(fuzz.offply_replay PROPERTIES ENVIRONMENT "${TK_SANITIZER_ENV}")
add_executable(fuzz_png_replay fuzz/fuzz_png.c fuzz/driver.c)
target_link_libraries(fuzz_png_replay PRIVATE texkit_io_static PkgConfig::DEFLATE)
target_include_directories(fuzz_png_replay PRIVATE ${PROJECT_SOURCE_DIR}/lib/io ${PROJECT_SOURCE_DIR}/lib/io/mesh ${PROJECT_SOURCE_DIR}/lib/io/codec ${PROJECT_SOURCE_DIR}/lib/core)
add_executable(fuzz_dds_replay fuzz/fuzz_dds.c fuzz/driver.c)
target_link_libraries(fuzz_dds_replay PRIVATE texkit_io_static)
target_include_directories(fuzz_dds_replay PRIVATE ${PROJECT_SOURCE_DIR}/lib/io ${PROJECT_SOURCE_DIR}/lib/core)
file(GLOB kept_dds ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/dds/*)
add_test(NAME fuzz.dds_replay COMMAND fuzz_dds_replay ${kept_dds})
file(GLOB own_png ${PROJECT_SOURCE_DIR}/data/*.png)
file(GLOB kept_png ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/png/*)
add_test(NAME fuzz.png_replay COMMAND fuzz_png_replay ${own_png} ${kept_png})
file(GLOB shared_obj ${TEXKIT_SHARED_DATA}/obj/*.obj)
file(GLOB shared_mtl ${TEXKIT_SHARED_DATA}/obj/*.mtl)
file(GLOB kept_obj ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/obj/*)
file(GLOB kept_mtl ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/mtl/*)
add_executable(fuzz_scene_replay fuzz/fuzz_scene.c fuzz/driver.c)
target_link_libraries(fuzz_scene_replay PRIVATE texkit_core_static)
file(GLOB kept_scene ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/scene/*)
add_test(NAME fuzz.scene_replay COMMAND fuzz_scene_replay ${kept_scene})
set_tests_properties(fuzz.scene_replay PROPERTIES ENVIRONMENT "${TK_SANITIZER_ENV}")
add_test(NAME fuzz.obj_replay COMMAND fuzz_obj_replay ${shared_obj} ${PROJECT_SOURCE_DIR}/data/cube.obj ${kept_obj})
add_test(NAME fuzz.mtl_replay COMMAND fuzz_mtl_replay ${shared_mtl} ${PROJECT_SOURCE_DIR}/data/cube.mtl ${kept_mtl})

# the tools, run as users run them
if(TARGET texconv AND TEXKIT_WITH_OIIO AND TEXKIT_WITH_OPENMESH)
  add_test(NAME cli.texconv COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/texconv.sh
           $<TARGET_FILE:texconv> ${TEXKIT_SHARED_DATA} ${CMAKE_CURRENT_BINARY_DIR}/tmp)
endif()

set_tests_properties(fuzz.obj_replay fuzz.mtl_replay fuzz.png_replay fuzz.dds_replay PROPERTIES ENVIRONMENT "${TK_SANITIZER_ENV}")
if(TARGET texconv AND TEXKIT_WITH_OIIO AND TEXKIT_WITH_OPENMESH)
  set_tests_properties(cli.texconv PROPERTIES ENVIRONMENT "${TK_SANITIZER_ENV}")
endif()
if(TARGET texmip AND TEXKIT_WITH_OIIO)
  add_test(NAME cli.texmip COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/texmip.sh
           $<TARGET_FILE:texmip> ${PROJECT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  set_tests_properties(cli.texmip PROPERTIES ENVIRONMENT "TK_SHARED_DATA=${TEXKIT_SHARED_DATA};${TK_SANITIZER_ENV}")
endif()

# the shared libraries export the API alone
get_target_property(io_type texkit_io TYPE)
if(io_type STREQUAL "SHARED_LIBRARY")
  add_test(NAME abi.api_only COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/abi.sh ${PROJECT_SOURCE_DIR}/lib/include
           ${CMAKE_C_COMPILER} ${CMAKE_CURRENT_BINARY_DIR}/tmp $<TARGET_FILE:texkit_core>
           $<TARGET_FILE:texkit_io> $<$<TARGET_EXISTS:texkit_oiio>:$<TARGET_FILE:texkit_oiio>>)
  if(TEXKIT_SANITIZE)
    set_tests_properties(abi.api_only PROPERTIES ENVIRONMENT "TK_ABI_CFLAGS=-fsanitize=address,undefined;${TK_SANITIZER_ENV}")
  endif()
endif()

if(TARGET texbump AND TEXKIT_WITH_OIIO)
  add_test(NAME cli.texbump COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/texbump.sh
           $<TARGET_FILE:texbump> ${PROJECT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  set_tests_properties(cli.texbump PROPERTIES ENVIRONMENT "${TK_SANITIZER_ENV}")
endif()

if(TARGET envbake AND TEXKIT_WITH_OIIO AND TEXKIT_WITH_OPENEXR)
  add_test(NAME cli.envbake COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/envbake.sh
           $<TARGET_FILE:envbake> ${TEXKIT_SHARED_DATA} ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  set_tests_properties(cli.envbake PROPERTIES ENVIRONMENT "${TK_SANITIZER_ENV}")
endif()

if(TARGET texuv)
  add_test(NAME cli.texuv COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/texuv.sh
           $<TARGET_FILE:texuv> ${PROJECT_SOURCE_DIR}/data ${TEXKIT_SHARED_DATA} ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  set_tests_properties(cli.texuv PROPERTIES ENVIRONMENT "${TK_SANITIZER_ENV}")
endif()

if(TARGET texpreview)
  add_test(NAME cli.texpreview COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/texpreview.sh
           $<TARGET_FILE:texpreview> ${PROJECT_SOURCE_DIR}/data ${TEXKIT_SHARED_DATA} ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  set_tests_properties(cli.texpreview PROPERTIES ENVIRONMENT
    "TK_BUILT_OPENMESH=$<BOOL:${TEXKIT_WITH_OPENMESH}>;TK_BUILT_OPENEXR=$<BOOL:${TEXKIT_WITH_OPENEXR}>;${TK_SANITIZER_ENV}")
endif()
# environments (EXR) and texmip's mip chains: OpenImageIO and OpenEXR
if(TARGET texpreview AND TARGET envbake AND TARGET texbump AND TEXKIT_WITH_OIIO AND TEXKIT_WITH_OPENEXR)
  add_test(NAME cli.preview2 COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/preview2.sh $<TARGET_FILE:texpreview>
           $<TARGET_FILE:envbake> $<TARGET_FILE:texbump> ${PROJECT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  set_tests_properties(cli.preview2 PROPERTIES ENVIRONMENT "${TK_SANITIZER_ENV}")
  # the README demo's renders and index.html, opened in headless Chromium
  add_test(NAME cli.demo_html COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/demo_html.sh $<TARGET_FILE_DIR:texpreview>
           ${PROJECT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  set_tests_properties(cli.demo_html PROPERTIES ENVIRONMENT "${TK_SANITIZER_ENV}" TIMEOUT 300)
endif()

# conformance with Mesa's software OpenGL through OSMesa (tests/gl): every
# scene drawn by llvmpipe and by softpipe and by lib/raster in GL mode. When
# scripts/test.sh runs (TK_REQUIRE_OSMESA=1: it installs libosmesa6-dev) a
# build without OSMesa fails here instead of skipping.
pkg_check_modules(OSMESA IMPORTED_TARGET osmesa)
if(OSMESA_FOUND)
  add_executable(gl_conformance gl/conformance.c)
  target_link_libraries(gl_conformance PRIVATE texkit_io_static PkgConfig::OSMESA m)
  set_target_properties(gl_conformance PROPERTIES BUILD_RPATH "${PROJECT_BINARY_DIR}/lib")
  # the sanitizers' settings without fast_unwind_on_malloc=0, under which
  # llvmpipe's JIT-compiled threads hang (Mesa's own leaks: lsan.supp)
  foreach(driver llvmpipe softpipe)
    add_test(NAME gl.conformance.${driver} COMMAND gl_conformance)
    set_tests_properties(gl.conformance.${driver} PROPERTIES ENVIRONMENT
      "GALLIUM_DRIVER=${driver};UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1;ASAN_OPTIONS=detect_leaks=1:intercept_tls_get_addr=0;LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
  endforeach()
else()
  if("$ENV{TK_REQUIRE_OSMESA}")
    set(osmesa_missing 1)
  else()
    set(osmesa_missing 77)
  endif()
  add_test(NAME gl.conformance COMMAND sh -c "echo 'OSMesa (Debian libosmesa6-dev) was not found when this build was configured'; exit ${osmesa_missing}")
  set_tests_properties(gl.conformance PROPERTIES SKIP_RETURN_CODE 77)
endif()

# every tool over every bad input, overwrite attempt and fault (tests/bad)
if(TARGET texconv AND TARGET texmip AND TEXKIT_WITH_OIIO)
  add_test(NAME bad.inputs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad/run.sh
           $<TARGET_FILE_DIR:texmip> ${PROJECT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  set_tests_properties(bad.inputs PROPERTIES ENVIRONMENT "${TK_SANITIZER_ENV}" TIMEOUT 900)
endif()

# output sets all or nothing, under faults at the k-th file (tests/cli/sets.sh)
if(TARGET envbake AND TARGET texmip AND TARGET texbump AND TARGET texuv AND TEXKIT_WITH_OIIO AND TEXKIT_WITH_OPENEXR)
  add_test(NAME cli.sets COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/sets.sh
           $<TARGET_FILE_DIR:texmip> ${PROJECT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  set_tests_properties(cli.sets PROPERTIES ENVIRONMENT "${TK_SANITIZER_ENV}")
endif()

# files named inside inputs (MTL, maps, scene lines) are inputs too (tests/cli/refs.sh)
if(TARGET texuv AND TARGET texconv AND TARGET texpreview AND TEXKIT_WITH_OIIO)
  add_test(NAME cli.refs COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/refs.sh
           $<TARGET_FILE_DIR:texuv> ${PROJECT_SOURCE_DIR}/data ${CMAKE_CURRENT_BINARY_DIR}/tmp)
  set_tests_properties(cli.refs PROPERTIES ENVIRONMENT "${TK_SANITIZER_ENV}")
endif()

# the core is pure C, whatever else is built
add_test(NAME core.pure_c COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/pure_c.sh $<TARGET_FILE:texkit_core>)

# an outside project links the installed texkit::texkit (not under sanitizers:
# the outside build does not know their flags)
if(NOT TEXKIT_SANITIZE)
  add_test(NAME consumer.find_package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.sh
           ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/tmp $<BOOL:${TEXKIT_WITH_OIIO}>)
endif()
tk_unit_test(test_mip texkit_core_static)
tk_unit_test(test_texture texkit_io_static)
tk_unit_test(test_bump texkit_core_static)
tk_unit_test(test_env texkit_io_static)
tk_unit_test(test_env_prefilter texkit_io_static)
tk_unit_test(test_uv texkit_io_static) # io: the shared meshes
tk_unit_test(test_raster texkit_io_static)
tk_unit_test(test_raster2 texkit_io_static)
tk_unit_test(test_mipio texkit_io_static)

# the environment layouts agree with OpenEXR's envmap functions (its C++ API)
if(TEXKIT_WITH_OPENEXR AND TARGET OpenEXR::OpenEXR)
  add_executable(test_envmap_openexr unit/test_envmap_openexr.cpp)
  target_link_libraries(test_envmap_openexr PRIVATE texkit_core_static OpenEXR::OpenEXR)
  add_test(NAME openexr.envmap COMMAND test_envmap_openexr)
endif()

# OpenImageIO's texture system reads our mip-mapped files (C++: its API is)
if(TEXKIT_WITH_OIIO)
  add_executable(test_oiio_texture unit/test_oiio_texture.cpp)
  target_link_libraries(test_oiio_texture PRIVATE texkit::texkit PkgConfig::OIIO)
  add_test(NAME oiio.texture_system COMMAND test_oiio_texture)
  # OpenImageIO 2.4 deletes its TextureSystemImpl through the base class with
  # a sized delete (ASan: new-delete-type-mismatch inside TextureSystem::destroy);
  # that one check is off for this test only
  set_tests_properties(oiio.texture_system PROPERTIES
    ENVIRONMENT "TK_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp;UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1;ASAN_OPTIONS=fast_unwind_on_malloc=0:detect_leaks=1:new_delete_type_mismatch=0;LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endif()
