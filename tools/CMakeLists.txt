find_package(OpenMP COMPONENTS C)
add_library(texkit_cli STATIC cli.c uptodate.c)
target_link_libraries(texkit_cli PUBLIC texkit::texkit)
target_include_directories(texkit_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
if(OpenMP_C_FOUND)
  target_link_libraries(texkit_cli PUBLIC OpenMP::OpenMP_C) # cli_passive_threads; several files at a time
endif()

foreach(tool texconv texmip texbump envbake texuv texpreview)
  add_executable(${tool} ${tool}.c)
  target_link_libraries(${tool} PRIVATE texkit_cli m)
  set_target_properties(${tool} PROPERTIES INSTALL_RPATH "$ORIGIN/${TEXKIT_BIN_TO_LIB}")
  install(TARGETS ${tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
target_sources(texpreview PRIVATE preview_maps.c) # part 2: environments and the other maps
