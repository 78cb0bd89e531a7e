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
# Every curve names columns of its CSV (a name that is not one would plot the row number).
if(err MATCHES "is not a column")
  message(FATAL_ERROR "a plot names a missing column: ${err}")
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
# Depth profiles (Fig. 5.4) and sliding-index maps (Fig. 5.22): past the transition the layer
# flows fastest at its free surface, and contacts close to sliding (I_p > 0.9) are more
# frequent at 20 deg than at rest (§5.4.1).
foreach(f depth_profile_10deg.csv depth_profile_35deg.csv sliding_index_0deg.csv
          sliding_index_20deg.csv plots/fig_5_4_depth_profiles.png
          plots/fig_5_22_sliding_index_20deg.png)
  if(NOT EXISTS ${WORK}/${f})
    message(FATAL_ERROR "missing output ${f}")
  endif()
endforeach()
string(JSON np LENGTH "${json}" angle_outputs depth_profiles)
math(EXPR last "${np} - 1")
string(JSON top GET "${json}" angle_outputs depth_profiles ${last} surface_speed)
string(JSON bottom GET "${json}" angle_outputs depth_profiles ${last} bottom_speed)
if(NOT top GREATER bottom)
  message(FATAL_ERROR "depth profile past the transition: surface speed ${top} <= bottom ${bottom}")
endif()
string(JSON rest GET "${json}" angle_outputs sliding_index_maps 0 fraction_above_0_9)
string(JSON tilted GET "${json}" angle_outputs sliding_index_maps 2 fraction_above_0_9)
if(NOT tilted GREATER rest)
  message(FATAL_ERROR "contacts with I_p > 0.9: ${tilted} at 20 deg, not above ${rest} at rest")
endif()
message(STATUS "surface/bottom speed at the last profile ${top}/${bottom} m/s; I_p > 0.9: ${rest} at 0 deg, ${tilted} at 20 deg")
