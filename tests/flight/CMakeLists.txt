offsite_add_tests(flight LIBS offsite_flight)
