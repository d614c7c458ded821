offsite_add_tests(planner LIBS offsite_planner)
