# expect: 'components' must be a mapping
name: nothing
