offsite_add_tests(evaluate LIBS offsite_evaluate TIMEOUT 300)
