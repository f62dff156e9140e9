# expect: top level must be a mapping
just a sentence
