# The generator of the bundled inputs (not installed): build/data/make_data data
add_executable(make_data make_data.c)
target_link_libraries(make_data PRIVATE texkit::texkit m)
