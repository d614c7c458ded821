offsite_add_tests(heights LIBS offsite_heights)
