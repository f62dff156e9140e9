log: bad_meta
terrain_before_m: {frame: [unclosed
