# An outside project: finds an installed texkit and links texkit::texkit.
cmake_minimum_required(VERSION 3.16)
project(texkit_consumer C)
find_package(texkit 0.1 REQUIRED)
add_executable(consumer main.c)
target_link_libraries(consumer PRIVATE texkit::texkit)
