atom_add_test(geometry_test geometry_test.cc LIBS atom)
