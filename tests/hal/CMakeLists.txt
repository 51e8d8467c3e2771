syclop_add_test(test_hal SOURCES test_sensor_file.cpp test_text_parse.cpp test_atomic_file.cpp
                         test_hostile_inputs.cpp test_worker_team.cpp
                LIBS syclop::hal)

file(GLOB children LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(child ${children})
  if(IS_DIRECTORY ${child} AND EXISTS ${child}/CMakeLists.txt)
    add_subdirectory(${child})
  endif()
endforeach()
