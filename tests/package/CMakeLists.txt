# A program outside the project that uses the installed package: CI builds and runs it
# (scripts/pixtrace.sh test) to check that find_package(pixtrace CONFIG) works for others.
cmake_minimum_required(VERSION 3.22)
project(pixtrace_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(pixtrace 0.1 CONFIG REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE pixtrace::pixtrace)
