offsite_add_tests(proxy LIBS offsite_proxy)
