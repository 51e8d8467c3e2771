# Fails when a C++ file of the tree is not formatted as .clang-format says.
file(GLOB_RECURSE files RELATIVE ${SOURCE_DIR}
     ${SOURCE_DIR}/algo/*.[ch]pp ${SOURCE_DIR}/hal/*.[ch]pp ${SOURCE_DIR}/drivers/*.[ch]pp
     ${SOURCE_DIR}/app/*.[ch]pp ${SOURCE_DIR}/tests/*.[ch]pp)
execute_process(COMMAND ${CLANG_FORMAT} --dry-run -Werror ${files}
                WORKING_DIRECTORY ${SOURCE_DIR} RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "clang-format: files differ from .clang-format (run clang-format -i):\n${err}")
endif()
