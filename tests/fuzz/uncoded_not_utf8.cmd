tensile check uncoded_not_utf8.cdn  # E001 without a place until model::load_file uses syntax::decode_source (E106)
