# expect: YAML syntax error
components:
  tank: {type: tank}
 vol: {type: volume, volume: 1 L}
