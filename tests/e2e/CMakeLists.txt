# End-to-end tests of the harness scripts (Debian's python3: it has numpy and matplotlib).
# The whole-loop tests (RunBenchmarkQuick, Resume, ColmapFusion) render and reconstruct
# images of `tiny` at the quick preset (minutes on 2 cores); -DOFFSITE_E2E_FULL=OFF
# registers them disabled for a fast inner loop. ColmapFusion skips itself when `colmap`
# is not installed; its coverage checks run when the binary has `offsite coverage`.
option(OFFSITE_E2E_FULL "Run the whole-loop end-to-end benchmark tests" ON)
set(e2e_env "OFFSITE_BUILD_DIR=${CMAKE_BINARY_DIR};OFFSITE_SOURCE_DIR=${OFFSITE_SOURCE_DIR}")
foreach(case RunBenchmarkQuick Resume NightlyRegression HeightsFromShadows EmitAndCollect Ceiling BadInput
        MvsRegistry FusionMinViews RankingTable CoverageColumns CoverageStep BudgetSettings BudgetPlan
        ColmapFusion CacheKeyCode)
  add_test(NAME e2e/${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/harness_test.py HarnessTest.test_${case})
  # A case that skips itself (unittest prints "skipped '<why>'") is reported as skipped.
  set_tests_properties(e2e/${case} PROPERTIES ENVIRONMENT "${e2e_env}" TIMEOUT 1500 SKIP_REGULAR_EXPRESSION
                       "skipped '")
endforeach()
# What users see of a run (report_test.py): the report standing alone and in headless
# Chromium (skipped when chromium is not installed), file permissions, progress.
foreach(case SelfContainedReport ReportScreenshot ReportLayout FileModes Progress ProgressFollow)
  add_test(NAME e2e/${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/report_test.py ReportTest.test_${case})
  set_tests_properties(e2e/${case} PROPERTIES ENVIRONMENT "${e2e_env}" TIMEOUT 1500 SKIP_REGULAR_EXPRESSION
                       "skipped '")
endforeach()
set_tests_properties(e2e/RunBenchmarkQuick e2e/Resume e2e/ColmapFusion PROPERTIES RUN_SERIAL TRUE)
if(NOT OFFSITE_E2E_FULL)
  set_tests_properties(e2e/RunBenchmarkQuick e2e/Resume e2e/ColmapFusion PROPERTIES DISABLED TRUE)
endif()

# Cluster runs (cluster_test.py): the step lock, the local Slurm cluster of scripts/cluster-up,
# failures. One sweep of the whole loop (tiny with the sparser grids at quick, three planners,
# two seeds) is computed once in build/e2e-cluster/: RunBenchmarkQuick runs its seed 0 there,
# SlurmSweep the rest through sbatch, ParallelSweep all of it again through GNU parallel on
# the same cache, and ClusterSweepCleanup deletes it. A test that needs Slurm reports a skip
# with cluster-up's reason when the cluster cannot start (it needs root, or sudo without a
# password).
set(cluster_env "${e2e_env};OFFSITE_E2E_CLUSTER_DIR=${CMAKE_BINARY_DIR}/e2e-cluster")
set_tests_properties(e2e/RunBenchmarkQuick PROPERTIES ENVIRONMENT "${cluster_env}" FIXTURES_SETUP cluster_seed0)
foreach(case ClusterTaskLines ClusterLock ClusterUp SlurmSweep ParallelSweep SlurmKillResubmit SlurmFailedJob)
  add_test(NAME e2e/${case}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cluster_test.py ClusterTest.test_${case})
  set_tests_properties(e2e/${case} PROPERTIES ENVIRONMENT "${cluster_env}" TIMEOUT 1800
                       SKIP_REGULAR_EXPRESSION "skipped '")
endforeach()
add_test(NAME e2e/ClusterSweepCleanup COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_BINARY_DIR}/e2e-cluster)
set_tests_properties(e2e/SlurmSweep PROPERTIES FIXTURES_SETUP cluster_sweep FIXTURES_REQUIRED cluster_seed0)
set_tests_properties(e2e/ParallelSweep PROPERTIES FIXTURES_REQUIRED cluster_sweep)
set_tests_properties(e2e/ClusterSweepCleanup PROPERTIES FIXTURES_CLEANUP "cluster_seed0;cluster_sweep")
set_tests_properties(e2e/SlurmSweep e2e/ParallelSweep e2e/SlurmKillResubmit PROPERTIES RUN_SERIAL TRUE)
if(NOT OFFSITE_E2E_FULL)
  set_tests_properties(e2e/SlurmSweep e2e/ParallelSweep PROPERTIES DISABLED TRUE)
endif()
