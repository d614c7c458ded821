offsite_add_tests(core LIBS offsite_core)
