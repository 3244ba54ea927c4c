# The layering of src/ (src/layers.txt) checked on the source tree.
exodyad_add_test(test_structure SOURCES test_layers.cpp layer_graph.cpp)
