# expect: YAML syntax error
# expect: indent with spaces
# at: 5
components:
	tank: {type: tank}
