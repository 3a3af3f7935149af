# tests for clients/
atom_add_test(dataset_test dataset_test.cc LIBS atom_dataset)
atom_add_test(bench_test bench_test.cc LIBS atom_bench_lib)
