# expect: only comments
# nothing here
