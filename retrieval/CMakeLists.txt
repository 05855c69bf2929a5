# The retrieval engine (tangent-constrained strand distance over the index, the paper's Eq. 1)
# arrives with its issue; the layer exists now so the link order is fixed: it links the indexer.
add_library(hair_retrieval INTERFACE)
target_link_libraries(hair_retrieval INTERFACE hair_indexer)
