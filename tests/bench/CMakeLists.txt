# Every bench once on tiny inputs with --json (tests/bench/run_bench.py): --help works, the
# document passes scripts/bench-report --check and renders into its section. Timings are
# never asserted. Scratch folders: <build>/tests_tmp/bench_<name>.
function(offsite_bench_test name)
  add_test(NAME bench/${name}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/run_bench.py
                   --bench $<TARGET_FILE:bench_${name}> --name ${name}
                   --scratch ${CMAKE_BINARY_DIR}/tests_tmp/bench_${name}
                   --source ${OFFSITE_SOURCE_DIR} -- ${ARGN})
  set_tests_properties(bench/${name} PROPERTIES TIMEOUT 600)
endfunction()

offsite_bench_test(heights tiny)
offsite_bench_test(planner --scene tiny --large tiny --runs 1)
offsite_bench_test(render --scene tiny --views 2 --sizes 160x120 --out {scratch}/render)
offsite_bench_test(mvs --synthetic {scratch}/synthetic --width 160 --height 120
                   --out {scratch}/mvs)
offsite_bench_test(evaluate --points 20000 --triangles 20000 --runs 1 --no-open3d
                   --offsite $<TARGET_FILE:offsite> --work {scratch}/evaluate)
