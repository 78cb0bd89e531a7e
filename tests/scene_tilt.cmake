# The small pbc tilt default (§5.1.3): every promised column and plot, quasi-static at small
# angles (I < 1e-3 below 15 deg: the faster tilt of the small default keeps the layer
# quasi-static), and an inertial transition detected between the layer's
# internal friction angle and the final angle (thesis pbc: 31 deg).
if(NOT DEFINED SEED)
  set(SEED 1)
endif()
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${MESOGRAN} tilt ${SCENES}/tilt_pbc_small.prm --quiet --out ${WORK}
                --set "Sample/Seed=${SEED}"
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "tilt failed (${rc}): ${err}")
endif()
message(STATUS "${err}")
foreach(f status parameters.prm timeseries.csv summary.json snapshots.xdmf plots/inertial_number.png
          plots/kinetic_energy.png plots/layer_q_p.png plots/porosity_phi80.png)
  if(NOT EXISTS ${WORK}/${f})
    message(FATAL_ERROR "missing output ${f}")
  endif()
endforeach()
file(STRINGS ${WORK}/timeseries.csv lines)
list(GET lines 0 header)
foreach(c step time slope_angle_deg kinetic_energy elastic_energy plastic_dissipation
          damping_dissipation external_work energy_residual unbalanced_force inertial_number
          porosity_phi80 q_layer1 p_layer1 q_layer5 p_layer5)
  if(NOT header MATCHES "(^|,)${c}(,|$)")
    message(FATAL_ERROR "timeseries.csv lacks column ${c}")
  endif()
endforeach()
file(READ ${WORK}/summary.json json)
string(JSON angle GET "${json}" transition_angle_deg)
if(angle STREQUAL "null" OR angle LESS 15 OR angle GREATER 39)
  message(FATAL_ERROR "inertial transition at '${angle}' deg (expected between 15 and 39)")
endif()
# Quasi-static at small angles: every tilt row below 15 deg has I < 1e-3.
string(REPLACE "," ";" cols "${header}")
list(FIND cols slope_angle_deg ia)
list(FIND cols inertial_number ii)
list(FIND cols phase ip)
list(REMOVE_AT lines 0)
foreach(row IN LISTS lines) # linear: list(GET) per index would be quadratic
  string(REPLACE "," ";" row "${row}")
  list(GET row ${ip} phase)
  list(GET row ${ia} a)
  list(GET row ${ii} inertial)
  if(phase EQUAL 3 AND a LESS 15 AND inertial GREATER 1e-3)
    message(FATAL_ERROR "inertial number ${inertial} at ${a} deg: the tilt is too fast")
  endif()
endforeach()
message(STATUS "inertial transition at ${angle} deg")
