# algo: the method itself, one library per stage (each folder's README says what it does and
# which section of the paper and of SPEC it implements). Plain C++20 on Eigen; no OS calls, no
# I/O. A stage links only the stages it may use, so an include across the rules does not
# compile:
#   core                      value types: vectors, rotations, poses, images, the map, Result
#   sensor        -> core     the virtual-point and exact models
#   simulator     -> sensor   scene BVH, renderer, camera response
#   extraction    -> sensor   landmark X-corners from a frame
#   matching      -> sensor   image base and Hausdorff kernels
#   solving       -> sensor   Levenberg-Marquardt and the pose solver
#   localization  -> extraction matching solving
#   calibration   -> extraction solving   (sensor calibration, landmark survey)
# syclop::algo is all of them, for the layers above.
function(syclop_algo_stage stage)
  file(GLOB sources CONFIGURE_DEPENDS ${stage}/src/*.cpp)
  if(sources)
    add_library(syclop_algo_${stage} ${sources})
    target_include_directories(syclop_algo_${stage} PUBLIC ${stage}/include PRIVATE ${stage}/src)
    target_link_libraries(syclop_algo_${stage} PUBLIC ${ARGN})
  else()
    add_library(syclop_algo_${stage} INTERFACE)
    target_include_directories(syclop_algo_${stage} INTERFACE ${stage}/include)
    target_link_libraries(syclop_algo_${stage} INTERFACE ${ARGN})
  endif()
  add_library(syclop::algo_${stage} ALIAS syclop_algo_${stage})
endfunction()

syclop_algo_stage(core Eigen3::Eigen)
syclop_algo_stage(sensor syclop::algo_core)
syclop_algo_stage(simulator syclop::algo_sensor)
syclop_algo_stage(extraction syclop::algo_sensor)
syclop_algo_stage(matching syclop::algo_sensor)
syclop_algo_stage(solving syclop::algo_sensor)
syclop_algo_stage(localization syclop::algo_extraction syclop::algo_matching syclop::algo_solving)
set_source_files_properties(localization/src/localizer.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
syclop_algo_stage(calibration syclop::algo_extraction syclop::algo_solving)

add_library(syclop_algo INTERFACE)
add_library(syclop::algo ALIAS syclop_algo)
target_link_libraries(syclop_algo INTERFACE syclop::algo_simulator syclop::algo_localization
                                            syclop::algo_calibration)
