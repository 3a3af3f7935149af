# tests for clients/
atom_add_test(dataset_test dataset_test.cc LIBS atom_dataset)
