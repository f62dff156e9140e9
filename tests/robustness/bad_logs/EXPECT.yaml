# Bad field logs and the error each must give. stage: read (read_log) or
# compare (against circuits/excavator_20t.yaml); at: the line the message names.
empty.csv: {stage: read, expect: ["the log file is empty"]}
header_only.csv: {stage: read, expect: ["0 data row(s); at least two"], at: 2}
single_row.csv: {stage: read, expect: ["1 data row(s); at least two"], at: 2}
binary.csv: {stage: read, expect: ["binary file"]}
not_utf8.csv: {stage: read, expect: ["not UTF-8"]}
semicolon_delimited.csv: {stage: read, expect: ["separated by semicolons", "','"], at: 1}
no_units_in_header.csv: {stage: read, expect: ["'boom.angle' has no unit", "signal [unit]"], at: 1}
unknown_unit.csv: {stage: read, expect: ["unknown unit [kPaa]"], at: 1}
time_not_first.csv: {stage: read, expect: ["first column must be 'time [s]'"], at: 1}
time_in_metres.csv: {stage: read, expect: ["not a time unit", "[s]"], at: 1}
duplicate_column.csv: {stage: read, expect: ["'boom.angle' appears twice"], at: 1}
ragged_row.csv: {stage: read, expect: ["row has 15 values, the header has 18"], at: 7}
text_cell.csv: {stage: read, expect: ["'8.5MPa?' is not a number", "boom_cyl.p_cap"], at: 9}
nan_time.csv: {stage: read, expect: ["time is missing (NaN)"], at: 11}
repeated_time.csv: {stage: read, expect: ["time repeats", "increase strictly"], at: 14}
decreasing_time.csv: {stage: read, expect: ["time runs backwards"], at: 17}
all_nan_column.csv: {stage: read, expect: ["'boom.angle' holds no numbers"]}
bad_meta.csv: {stage: read, expect: ["meta file is not valid YAML", "bad_meta.meta.yaml"]}
meta_not_mapping.csv: {stage: read, expect: ["meta file must be a YAML mapping"]}
missing_drive_column.csv: {stage: compare, expect: ["no column 'boom.cmd'", "channels.drive"]}
wrong_unit_for_channel.csv: {stage: compare, expect: ["'boom_cyl.p_cap' is in [m]", "[Pa]", "fix the unit"]}
angle_in_pressure_unit.csv: {stage: compare, expect: ["'boom.angle' is in [bar]", "[rad]"]}
overflow_cell.csv: {stage: read, expect: ["'-inf' is not a finite number", "leave the cell empty"], at: 5}
overflow_in_si.csv: {stage: read, expect: ["overflows when converted to SI from [bar]"], at: 5}
