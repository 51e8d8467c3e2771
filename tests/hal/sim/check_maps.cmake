# Fails when the generated maps, board/maps/{paper-lab,calib-box}/, differ from what
# board/maps/generate.py makes now (board/maps/tape-room/ is written by hand).
set(out ${BINARY_DIR}/generated-maps)
file(REMOVE_RECURSE ${out})
execute_process(COMMAND ${PYTHON} -B ${SOURCE_DIR}/board/maps/generate.py ${out}
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "generate.py failed:\n${err}")
endif()
foreach(f paper-lab/scene.obj paper-lab/scene.mtl paper-lab/landmarks.csv
          calib-box/scene.obj calib-box/scene.mtl calib-box/landmarks.csv calib-box/pattern.toml)
  execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${out}/${f}
                          ${SOURCE_DIR}/board/maps/${f} RESULT_VARIABLE diff)
  if(NOT diff EQUAL 0)
    message(FATAL_ERROR "board/maps/${f} is not what board/maps/generate.py makes: regenerate it")
  endif()
endforeach()
