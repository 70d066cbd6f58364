cmake_minimum_required(VERSION 3.16)
project(texkit VERSION 0.1.0 LANGUAGES C CXX)

# ---- options -------------------------------------------------------------
option(TEXKIT_WITH_OIIO     "image files through OpenImageIO"        ON)
option(TEXKIT_WITH_OCIO     "colour spaces through OpenColorIO"      ON)
option(TEXKIT_WITH_OPENMESH "OFF/PLY/STL and adjacency via OpenMesh" ON)
option(TEXKIT_WITH_OPENEXR  "mip-mapped EXR through OpenEXR's C API"  ON)
option(TEXKIT_OIIO_MODULE   "OpenImageIO bridge loaded when first needed" ON)
option(TEXKIT_BUILD_TOOLS   "build the command-line tools"           ON)
option(TEXKIT_BUILD_TESTS   "build the tests"                        ON)
option(TEXKIT_SANITIZE      "build with AddressSanitizer and UBSan"  OFF)
option(BUILD_SHARED_LIBS    "build shared libraries"                 ON)
set(TEXKIT_SHARED_DATA "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "real inputs used by the tests (../shared/data)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_C_VISIBILITY_PRESET hidden)
set(CMAKE_CXX_VISIBILITY_PRESET hidden)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

include(GNUInstallDirs)
# Installed binaries find texkit's libraries relative to where they are, from
# any prefix (cmake --install --prefix P): the libraries and the OpenImageIO
# module look beside themselves, the tools in ../lib (tools/CMakeLists.txt).
set(CMAKE_INSTALL_RPATH "$ORIGIN")
file(RELATIVE_PATH TEXKIT_BIN_TO_LIB "${CMAKE_INSTALL_FULL_BINDIR}" "${CMAKE_INSTALL_FULL_LIBDIR}")

# Determinism (DESIGN.md): no fast-math, no contraction of a*b+c into fma.
add_compile_options(-Wall -Wextra -ffp-contract=off)
# Mistakes a C compiler only warns about: a call with its arguments in the wrong order, a missing prototype.
add_compile_options($<$<COMPILE_LANGUAGE:C>:-Werror=int-conversion> $<$<COMPILE_LANGUAGE:C>:-Werror=incompatible-pointer-types> $<$<COMPILE_LANGUAGE:C>:-Werror=implicit-function-declaration>)
if(TEXKIT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
if(TEXKIT_WITH_OIIO)
  pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
endif()
if(TEXKIT_WITH_OCIO)
  pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO)
endif()
if(TEXKIT_WITH_OPENMESH)
  find_package(OpenMesh REQUIRED)
endif()
if(TEXKIT_WITH_OPENEXR)
  find_package(OpenEXR 3 REQUIRED)
endif()

add_subdirectory(lib)
if(TEXKIT_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(TEXKIT_WITH_OIIO)
  add_subdirectory(data)
endif()
if(TEXKIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TEXKIT_BUILD_TOOLS AND TEXKIT_WITH_OIIO)
  add_subdirectory(bench)
endif()

# ---- install: headers, libraries, CMake package, pkg-config -------------
include(CMakePackageConfigHelpers)
install(DIRECTORY lib/include/texkit DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT texkitTargets NAMESPACE texkit:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/texkit)
configure_package_config_file(cmake/texkitConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/texkitConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/texkit)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/texkitConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/texkitConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/texkitConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/texkit)
# relocatable: the prefix is found from where the .pc file is
file(RELATIVE_PATH TEXKIT_PC_TO_PREFIX "${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig" "${CMAKE_INSTALL_PREFIX}")
string(REGEX REPLACE "/$" "" TEXKIT_PC_TO_PREFIX "${TEXKIT_PC_TO_PREFIX}")
configure_file(cmake/texkit.pc.in ${CMAKE_CURRENT_BINARY_DIR}/texkit.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/texkit.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
