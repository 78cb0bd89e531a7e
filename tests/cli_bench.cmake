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
