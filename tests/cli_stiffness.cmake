# Contact/Stiffness reading: kn_over_D reads Young modulus as Table 4.1's kn/D, which doubles
# kn of Eq. 2.7; the stable time step (2.28), sqrt(m/kn), falls by sqrt(2) on the same packing.
foreach(reading young kn_over_D)
  file(REMOVE_RECURSE ${WORK}/${reading})
  execute_process(COMMAND ${MESOGRAN} biaxial --quiet --out ${WORK}/${reading}
                  --set "Sample/Number of grains=200" --set "Contact/Stiffness reading=${reading}"
                  --set "Preparation/Maximum steps=10" --set "Preparation/Accept invalid sample=true"
                  --set "Loading/Final axial strain=1e-5" --set "Meso analysis/Enabled=false"
                  --set "Output/Plots=false" --set "Output/Timeseries interval=1"
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${reading}: exit ${rc}: ${err}")
  endif()
  file(STRINGS ${WORK}/${reading}/timeseries.csv lines)
  list(GET lines 0 header)
  string(REPLACE "," ";" names "${header}")
  list(FIND names dt col)
  list(GET lines 1 row)
  string(REPLACE "," ";" v "${row}")
  list(GET v ${col} dt_${reading})
endforeach()
# Ratio to 1e-6, in integer arithmetic on the printed values (10 significant digits).
string(REGEX REPLACE "e.*" "" a "${dt_young}")
string(REGEX REPLACE "e.*" "" b "${dt_kn_over_D}")
string(REGEX REPLACE ".*e" "" ea "${dt_young}")
string(REGEX REPLACE ".*e" "" eb "${dt_kn_over_D}")
string(REPLACE "." "" ai "${a}")
string(REPLACE "." "" bi "${b}")
string(SUBSTRING "${ai}000000" 0 7 ai)
string(SUBSTRING "${bi}000000" 0 7 bi)
math(EXPR decades "${ea} - (${eb})")
if(decades EQUAL 1)
  math(EXPR ai "${ai} * 10")
elseif(NOT decades EQUAL 0)
  message(FATAL_ERROR "dt ${dt_young} and ${dt_kn_over_D} are not within a decade")
endif()
math(EXPR ratio "${ai} * 1000000 / ${bi}")
message(STATUS "dt young ${dt_young}, kn_over_D ${dt_kn_over_D}: ratio x 1e6 = ${ratio}")
if(ratio LESS 1414200 OR ratio GREATER 1414228)
  message(FATAL_ERROR "dt ratio ${ratio} / 1e6, expected sqrt(2) = 1.414214")
endif()
