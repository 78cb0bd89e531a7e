# SIGINT writes a checkpoint and exits with code 3; --resume then finishes the run with a
# timeseries identical to the uninterrupted run's. SCENE: biaxial or tilt.
file(REMOVE_RECURSE ${WORK})
# Runs of ~5 s, so that SIGINT at 1.5 s lands mid-run.
if(SCENE STREQUAL "tilt")
  set(args --quiet --set "Output/Plots=false" --set "Sample/Number of grains=150"
      --set "Tilt/Box width=0.25" --set "Tilt/Box height=0.45" --set "Tilt/Final angle=10" --set "Preparation/Maximum steps=100000"
      # 150 grains do not settle to 1e-5 in that budget; the test is about resume, not the sample
      --set "Preparation/Accept invalid sample=true")
else()
  set(args --quiet --set "Output/Plots=false" --set "Sample/Number of grains=400"
      --set "Loading/Final axial strain=0.1")
endif()
execute_process(COMMAND ${MESOGRAN} ${SCENE} ${args} --out ${WORK}/full RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "uninterrupted run failed: ${rc}")
endif()
execute_process(COMMAND timeout --preserve-status -s INT 1.5 ${MESOGRAN} ${SCENE} ${args} --out ${WORK}/cut RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 3)
  message(FATAL_ERROR "interrupted run should exit 3 (it exited ${rc}): ${err}")
endif()
file(READ ${WORK}/cut/status status)
if(NOT status MATCHES "^interrupted")
  message(FATAL_ERROR "status after SIGINT is '${status}'")
endif()
execute_process(COMMAND ${MESOGRAN} run --quiet --resume ${WORK}/cut RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "resume failed (${rc}): ${err}")
endif()
file(READ ${WORK}/full/timeseries.csv a)
file(READ ${WORK}/cut/timeseries.csv b)
if(NOT a STREQUAL b)
  message(FATAL_ERROR "resumed timeseries differs from the uninterrupted one")
endif()
message(STATUS "resumed run identical to the uninterrupted one")
