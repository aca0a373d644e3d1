# CTest script: runs offroad_soak twice, as two processes, with the same arguments. Each run must
# pass its own checks (exit status 0, ok=1), and both must print the same digest (every command,
# A* path, the trajectory and the final cost map, bit for bit): determinism across processes.
#   cmake -DSOAK=<offroad_soak> -DMINUTES=<m> -P soak_twice.cmake
foreach(run 1 2)
  execute_process(COMMAND "${SOAK}" --minutes "${MINUTES}" RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  message("${out}${err}")
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "offroad_soak run ${run} failed (exit status ${rc})")
  endif()
  if(NOT out MATCHES "digest=([0-9a-f]+)")
    message(FATAL_ERROR "offroad_soak run ${run} printed no digest")
  endif()
  set(digest_${run} "${CMAKE_MATCH_1}")
endforeach()
if(NOT digest_1 STREQUAL digest_2)
  message(FATAL_ERROR "two identical soak runs differ: digest ${digest_1} vs ${digest_2}")
endif()
message("both runs: digest=${digest_1}")
