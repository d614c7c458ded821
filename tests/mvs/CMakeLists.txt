find_package(TBB REQUIRED)
offsite_add_tests(mvs LIBS offsite_mvs offsite_core TBB::tbb)
