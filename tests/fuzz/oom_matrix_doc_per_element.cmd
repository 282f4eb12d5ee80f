tensile check oom_matrix_doc_per_element.cdn  # oom: seed 20261224 case 1648, from tests/codyn/con_vector_state.cdn
