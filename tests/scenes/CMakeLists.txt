offsite_add_tests(scenes LIBS offsite_scenes)
