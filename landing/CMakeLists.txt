perch_add_module(landing DEPS perch::core perch::mapping)
