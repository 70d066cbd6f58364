# One CTest per TEST(name) case, read from the source so the list cannot
# drift from the code.
function(tk_unit_test exe)
  add_executable(${exe} unit/${exe}.c)
  target_link_libraries(${exe} PRIVATE ${ARGN} m)
  target_include_directories(${exe} PRIVATE unit)
  file(STRINGS unit/${exe}.c lines REGEX "^TEST\\(")
  foreach(line IN LISTS lines)
    string(REGEX REPLACE "^TEST\\(([a-z0-9_]+)\\).*" "\\1" name "${line}")
    add_test(NAME ${exe}.${name} COMMAND ${exe} ${name})
    set_tests_properties(${exe}.${name} PROPERTIES
      ENVIRONMENT "TK_SHARED_DATA=${TEXKIT_SHARED_DATA};TK_TEST_TMP=${CMAKE_CURRENT_BINARY_DIR}/tmp")
  endforeach()
endfunction()

file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)
tk_unit_test(test_core texkit::core)
tk_unit_test(test_mesh texkit::texkit)
tk_unit_test(test_io texkit::texkit)
tk_unit_test(test_shared texkit::texkit)
