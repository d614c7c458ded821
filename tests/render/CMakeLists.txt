find_package(SQLite3 REQUIRED)
offsite_add_tests(render LIBS offsite_render offsite_scenes SQLite::SQLite3)
