# Each library is compiled once, into OBJECT libraries, and linked twice:
# as the installed library (shared: only the tk_ API exported, every tk__
# internal hidden) and, in shared builds, as a static archive that the
# tests and benchmarks link to reach the internals they check.
set(TK_INCLUDE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|i.86" AND CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  set(simd_kernels ON)
else()
  set(simd_kernels OFF)
endif()
find_package(OpenMP COMPONENTS C)

# cpu.c: the SIMD level the processor allows, in each shared library that
# has SIMD loops (its own hidden copy).
add_library(texkit_cpu_obj OBJECT core/cpu.c)
target_include_directories(texkit_cpu_obj PRIVATE include core)
target_compile_definitions(texkit_cpu_obj PRIVATE TK_SIMD_KERNELS=$<BOOL:${simd_kernels}>)

# texkit::core - pure C11, libc/libm only.
add_library(texkit_core_obj OBJECT
  core/status.c core/ctx.c core/image.c core/color.c core/convert.c
  core/simd_avx2.c core/simd_avx512.c
  mesh/mesh.c mesh/halfedge.c mesh/normals.c mesh/tangent.c
  mip/mip.c mip/chain.c mip/engine.c mip/ring.c mip/passes.c mip/box2.c mip/post.c mip/stats.c
  mip/stats_avx2.c mip/stats_avx512.c mip/coverage.c mip/filter.c mip/nonfinite.c mip/resize.c
  mip/prefilter.c mip/given.c
  texture/texture.c
  bump/bump.c bump/integrate.c bump/dct.c bump/roughness.c bump/scales.c
  env/layout.c env/convert.c env/sh.c env/prefilter.c
  uv/project.c uv/atlas.c uv/param.c uv/pack.c uv/metrics.c uv/layout.c
  raster/raster.c raster/shade.c raster/tri.c raster/scene.c
  raster/envmap.c raster/maps.c raster/displace.c raster/ball.c)
target_include_directories(texkit_core_obj PUBLIC ${TK_INCLUDE})
target_include_directories(texkit_core_obj PRIVATE core mesh)
# sqrtf and friends vectorize only without errno (no value changes: the
# stages' loops are written to be vectorized, as the mip engine's)
set_source_files_properties(bump/bump.c bump/integrate.c env/layout.c env/convert.c PROPERTIES COMPILE_OPTIONS "-fno-math-errno")
# KissFFT (BSD-3) for the bump stage's integration: C, like the core
pkg_check_modules(KISSFFT REQUIRED IMPORTED_TARGET GLOBAL kissfft-float)
target_link_libraries(texkit_core_obj PRIVATE PkgConfig::KISSFFT)
if(simd_kernels)
  # the hand-written kernels: the scheme's in core, each stage's beside it
  set_source_files_properties(core/simd_avx2.c mip/stats_avx2.c PROPERTIES COMPILE_OPTIONS "-mavx2;-mf16c")
  set_source_files_properties(core/simd_avx512.c mip/stats_avx512.c PROPERTIES COMPILE_OPTIONS
    "-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mavx512vbmi;-mf16c")
endif()
# the pixel loops are written to be vectorized: -O3 (GCC's -O2 vectorizes only
# loops that need no alias checks); -ffp-contract=off keeps the bytes equal
# with and without SIMD
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(texkit_core_obj PRIVATE $<$<OR:$<CONFIG:Release>,$<CONFIG:RelWithDebInfo>>:-O3>)
endif()
set(core_libs m PkgConfig::KISSFFT)
if(OpenMP_C_FOUND)
  target_link_libraries(texkit_core_obj PRIVATE OpenMP::OpenMP_C)
  list(APPEND core_libs OpenMP::OpenMP_C)
endif()
add_library(texkit_core $<TARGET_OBJECTS:texkit_core_obj> $<TARGET_OBJECTS:texkit_cpu_obj>)
target_include_directories(texkit_core PUBLIC ${TK_INCLUDE})
target_link_libraries(texkit_core PRIVATE ${core_libs})
set(tk_map ${CMAKE_CURRENT_SOURCE_DIR}/texkit.map)
if(BUILD_SHARED_LIBS AND CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_link_options(texkit_core PRIVATE "LINKER:--version-script=${tk_map}")
  set_property(TARGET texkit_core APPEND PROPERTY LINK_DEPENDS ${tk_map})
endif()
set_target_properties(texkit_core PROPERTIES EXPORT_NAME core LINKER_LANGUAGE C
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
add_library(texkit::core ALIAS texkit_core)
if(BUILD_SHARED_LIBS)
  add_library(texkit_core_static STATIC $<TARGET_OBJECTS:texkit_core_obj> $<TARGET_OBJECTS:texkit_cpu_obj>)
  target_include_directories(texkit_core_static PUBLIC ${TK_INCLUDE})
  target_link_libraries(texkit_core_static PUBLIC ${core_libs})
else()
  add_library(texkit_core_static ALIAS texkit_core)
endif()

# texkit::io - the edges: files, colour spaces, meshes. C++ only in the bridges.
set(io_sources io/io.c io/file.c
  io/mesh/text.c io/mesh/obj.c io/mesh/mtl.c io/mesh/offply.c
  io/codec/dds.c io/codec/dds_read.c io/codec/tiff_write.c io/codec/png.c io/codec/sha1.c io/codec/attr.c io/codec/meta.c
  io/bridge/oiio_load.c)
# The OpenImageIO bridge: a module loaded when a file first needs it (its
# ~260 shared libraries cost every process 0.25 s at start), or linked in
# for static builds and with TEXKIT_OIIO_MODULE=OFF.
get_target_property(core_type texkit_core TYPE)
if(TEXKIT_WITH_OIIO AND TEXKIT_OIIO_MODULE AND core_type STREQUAL "SHARED_LIBRARY")
  set(oiio_module ON)
else()
  set(oiio_module OFF)
endif()
if(TEXKIT_WITH_OIIO AND NOT oiio_module)
  list(APPEND io_sources io/bridge/image_oiio.cpp)
endif()
if(TEXKIT_WITH_OCIO)
  list(APPEND io_sources io/bridge/color_ocio.cpp)
endif()
if(TEXKIT_WITH_OPENEXR)
  list(APPEND io_sources io/codec/exr_core.c io/codec/exr_read.c io/codec/exr_planes.c)
endif()
if(TEXKIT_WITH_OPENMESH)
  list(APPEND io_sources io/bridge/mesh_openmesh.cpp)
endif()
add_library(texkit_io_obj OBJECT ${io_sources})
target_include_directories(texkit_io_obj PRIVATE include core mesh io io/codec io/mesh io/bridge)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang") # the PNG and EXR loops, as the core's
  set_source_files_properties(io/codec/png.c io/codec/exr_read.c io/codec/exr_core.c PROPERTIES COMPILE_OPTIONS
    "$<$<OR:$<CONFIG:Release>,$<CONFIG:RelWithDebInfo>>:-O3>")
endif()
set(oiio_module_name "libtexkit_oiio-${PROJECT_VERSION}.so")
target_compile_definitions(texkit_io_obj PRIVATE
  TK_OIIO_MODULE=$<BOOL:${oiio_module}> TK_OIIO_MODULE_NAME="${oiio_module_name}"
  TK_HAVE_OIIO=$<BOOL:${TEXKIT_WITH_OIIO}>
  TK_HAVE_OCIO=$<BOOL:${TEXKIT_WITH_OCIO}>
  TK_HAVE_OPENMESH=$<BOOL:${TEXKIT_WITH_OPENMESH}>
  TK_HAVE_OPENEXR=$<BOOL:${TEXKIT_WITH_OPENEXR}>)
set(io_libs)
if(TEXKIT_WITH_OIIO AND NOT oiio_module)
  list(APPEND io_libs PkgConfig::OIIO)
endif()
if(oiio_module)
  list(APPEND io_libs ${CMAKE_DL_LIBS} Threads::Threads)
  # the module has its own hidden copies of the parts of texkit_io it calls:
  # file.c (temporary outputs), dds_read.c (the DDS size check), meta.c and
  # sha1.c (the texture metadata)
  add_library(texkit_oiio MODULE io/bridge/image_oiio.cpp io/file.c io/codec/dds_read.c io/codec/meta.c io/codec/sha1.c)
  target_include_directories(texkit_oiio PRIVATE core io io/codec io/mesh io/bridge)
  target_link_libraries(texkit_oiio PRIVATE texkit_io texkit_core PkgConfig::OIIO)
  target_compile_definitions(texkit_oiio PRIVATE TK_OIIO_MODULE=1)
  target_link_options(texkit_oiio PRIVATE "LINKER:--version-script=${CMAKE_CURRENT_SOURCE_DIR}/io/bridge/oiio_module.map")
  set_target_properties(texkit_oiio PROPERTIES OUTPUT_NAME "texkit_oiio-${PROJECT_VERSION}" PREFIX "lib")
  install(TARGETS texkit_oiio LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
endif()
if(TEXKIT_WITH_OCIO)
  list(APPEND io_libs PkgConfig::OCIO)
endif()
if(TEXKIT_WITH_OPENMESH)
  list(APPEND io_libs OpenMeshCore)
endif()
if(TEXKIT_WITH_OPENEXR)
  list(APPEND io_libs OpenEXR::OpenEXRCore)
endif()
# libtiff for the TIFF container (tiles compressed by us); deflate for the
# TIFF tiles, the EXR ZIP codec and the PNG reader
pkg_check_modules(TIFF REQUIRED IMPORTED_TARGET libtiff-4)
list(APPEND io_libs PkgConfig::TIFF)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET GLOBAL libdeflate) # GLOBAL: the PNG fuzz target too
list(APPEND io_libs PkgConfig::DEFLATE)
if(OpenMP_C_FOUND)
  list(APPEND io_libs OpenMP::OpenMP_C) # tiles compressed in parallel
endif()
target_link_libraries(texkit_io_obj PRIVATE ${io_libs}) # their include paths and flags
if(BUILD_SHARED_LIBS) # the SIMD level: a copy of its own
  add_library(texkit_io $<TARGET_OBJECTS:texkit_io_obj> $<TARGET_OBJECTS:texkit_cpu_obj>)
  add_library(texkit_io_static STATIC $<TARGET_OBJECTS:texkit_io_obj>)
  target_link_libraries(texkit_io_static PUBLIC texkit_core_static ${io_libs})
else() # texkit_core's
  add_library(texkit_io $<TARGET_OBJECTS:texkit_io_obj>)
  add_library(texkit_io_static ALIAS texkit_io)
endif()
target_link_libraries(texkit_io PUBLIC texkit_core PRIVATE ${io_libs})
if(BUILD_SHARED_LIBS AND CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  target_link_options(texkit_io PRIVATE "LINKER:--version-script=${tk_map}")
  set_property(TARGET texkit_io APPEND PROPERTY LINK_DEPENDS ${tk_map})
endif()
set_target_properties(texkit_io PROPERTIES EXPORT_NAME io
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
add_library(texkit::io ALIAS texkit_io)

# texkit::texkit - everything.
add_library(texkit INTERFACE)
target_link_libraries(texkit INTERFACE texkit_core texkit_io)
if(oiio_module)
  add_dependencies(texkit texkit_oiio) # what links texkit gets the bridge built too
endif()
set_target_properties(texkit PROPERTIES EXPORT_NAME texkit)
add_library(texkit::texkit ALIAS texkit)

install(TARGETS texkit_core texkit_io texkit EXPORT texkitTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
