# Adds tests/emulated-board to the cross-arm64 build, which names this file in
# CMAKE_PROJECT_INCLUDE. Its CMakeLists.txt is read at the end of the top-level one (a deferred
# call may not add a subdirectory, so it is included), when the tree's options and targets exist.
# An add_subdirectory(emulated-board) line at the end of tests/CMakeLists.txt would replace this.
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL include
               ${CMAKE_SOURCE_DIR}/tests/emulated-board/CMakeLists.txt)
