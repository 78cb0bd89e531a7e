# The benchmark runs and prints every promised JSON key (its figures are read by people, not
# asserted: timings on shared machines are noise).
execute_process(COMMAND ${MESOGRAN} bench --grains 600 --steps 200 --json RESULT_VARIABLE rc
                OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bench failed (${rc}): ${err}")
endif()
foreach(key grains steps particle_steps_per_second contacts_per_grain peak_rss_bytes
            engine_state_bytes_per_grain profile_seconds)
  if(NOT out MATCHES "\"${key}\": ")
    message(FATAL_ERROR "bench JSON lacks ${key}: ${out}")
  endif()
endforeach()
string(JSON grains GET "${out}" grains)
if(NOT grains EQUAL 600)
  message(FATAL_ERROR "bench reports ${grains} grains, asked 600")
endif()
message(STATUS "bench JSON complete")
# Two threads: the one-thread run of the same steps and the efficiency, in the same JSON; and
# the LAMMPS input of the same packing (run by tools/peer/lammps_bench.sh where lmp exists).
file(REMOVE_RECURSE ${WORK})
execute_process(COMMAND ${MESOGRAN} bench --grains 3000 --steps 100 --threads 2 --rounds 1 --json
                        --lammps ${WORK}/lammps
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "bench --threads 2 failed (${rc}): ${err}")
endif()
foreach(key one_thread_particle_steps_per_second speedup_over_one_thread parallel_efficiency)
  string(JSON v ERROR_VARIABLE e GET "${out}" ${key})
  if(e OR NOT v GREATER 0)
    message(FATAL_ERROR "bench --threads 2: ${key} missing or not positive: ${out}")
  endif()
endforeach()
file(READ ${WORK}/lammps/in.bench lmp)
file(STRINGS ${WORK}/lammps/packing.data atoms REGEX "^[0-9]+ 1 ")
list(LENGTH atoms n)
if(NOT lmp MATCHES "gran/hooke/history" OR NOT lmp MATCHES "run 100\n" OR NOT n EQUAL 3000)
  message(FATAL_ERROR "LAMMPS input incomplete (${n} atoms): ${lmp}")
endif()
# A second export into the same folder is refused: nothing is overwritten.
execute_process(COMMAND ${MESOGRAN} bench --grains 3000 --steps 10 --lammps ${WORK}/lammps
                RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
if(NOT rc EQUAL 2)
  message(FATAL_ERROR "a non-empty --lammps folder was not refused (${rc}): ${err}")
endif()
