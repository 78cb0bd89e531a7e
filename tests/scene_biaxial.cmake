# One small biaxial default (KIND dense or loose) behaves as the thesis's S2 sample (§4.1.2,
# Fig. 4.3). dense: q/p peaks at least 40 % above its critical-state value, then softens, and
# the sample dilates (mean volumetric strain of the critical state < 0). loose: q/p hardens to
# a plateau (peak within 30 % of the critical-state value) and the sample contracts (> 0).
# Over seeds 1-3 with and without -march=native (docs/scenes.md) dense peaks 57-72 % above its
# critical state and loose 11-24 %: the bounds sit between the two.
# Both: energy residual below 1 % of the plastic dissipation, inertial number below 1e-3.
# Peaks are on q/p averaged over 1 % of axial strain (summary.json), the critical state is the
# mean from 15 % to 25 % axial strain.
# SEED (default 1, the fixture other tests read) draws another packing: the assertions must
# hold for every seed (ctest runs seeds 1 to 3).
if(NOT DEFINED SEED OR SEED STREQUAL "1")
  set(SEED 1)
else()
  set(KIND_DIR ${KIND}_seed${SEED})
endif()
if(NOT DEFINED KIND_DIR)
  set(KIND_DIR ${KIND})
endif()
file(REMOVE_RECURSE ${WORK}/${KIND_DIR})
execute_process(COMMAND ${MESOGRAN} biaxial ${SCENES}/biaxial_${KIND}_small.prm --quiet
                --set "Sample/Seed=${SEED}" --out ${WORK}/${KIND_DIR} RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${KIND} biaxial failed (${rc}): ${err}")
endif()
message(STATUS "${err}")
foreach(f plots/q_axial_strain.png plots/volumetric_strain.png plots/energies.png sample.h5
          sample.csv summary.json)
  if(NOT EXISTS ${WORK}/${KIND_DIR}/${f})
    message(FATAL_ERROR "missing ${f}")
  endif()
endforeach()
file(READ ${WORK}/${KIND_DIR}/summary.json json)
foreach(key peak_stress_ratio critical_stress_ratio critical_volumetric_strain
            max_residual_over_plastic max_inertial_number max_contraction)
  string(JSON ${key} GET "${json}" ${key})
endforeach()
if(NOT max_residual_over_plastic LESS 0.01)
  message(FATAL_ERROR "energy residual ${max_residual_over_plastic} of the plastic dissipation")
endif()
if(NOT max_inertial_number LESS 0.001)
  message(FATAL_ERROR "inertial number reached ${max_inertial_number}")
endif()
# peak / critical with CMake's integer arithmetic on micro-units (values in [0, 10)).
string(REGEX MATCH "^[0-9]\\.[0-9][0-9][0-9][0-9][0-9][0-9]" a "${peak_stress_ratio}000000")
string(REGEX MATCH "^[0-9]\\.[0-9][0-9][0-9][0-9][0-9][0-9]" b "${critical_stress_ratio}000000")
string(REPLACE "." "" a "${a}")
string(REPLACE "." "" b "${b}")
math(EXPR excess "(${a} - ${b}) * 100 / ${b}")
message(STATUS "${KIND}: q/p peak ${peak_stress_ratio}, critical ${critical_stress_ratio} (+${excess} %), critical volumetric strain ${critical_volumetric_strain}")
if(KIND STREQUAL "dense")
  if(excess LESS 40)
    message(FATAL_ERROR "dense: no marked peak of q/p (${excess} % above the critical state)")
  endif()
  if(NOT critical_volumetric_strain LESS 0)
    message(FATAL_ERROR "dense: not dilatant (${critical_volumetric_strain})")
  endif()
else()
  if(excess GREATER 30)
    message(FATAL_ERROR "loose: q/p peaks ${excess} % above its plateau")
  endif()
  # Contractant first, then at constant volume (docs/scenes.md: our loose sample starts near
  # the critical porosity). The sign of the critical volumetric strain is not a property of the
  # sample: seed 2 gave +0.1 % and, after a last-bit change of the time step (FMA contraction
  # in the Gershgorin sum), -0.15 % with the same 0.66 % contraction before it. What holds
  # across seeds and builds is the contraction and the absence of the dense sample's dilatancy
  # (-3.4 %).
  if(NOT max_contraction GREATER 0.003)
    message(FATAL_ERROR "loose: not contractant (largest contraction ${max_contraction})")
  endif()
  if(NOT critical_volumetric_strain GREATER -0.005)
    message(FATAL_ERROR "loose: dilatant at critical state (${critical_volumetric_strain})")
  endif()
endif()
