# expectations for corpus files that cannot carry a '# expect:' comment
empty.yaml: ["empty"]
binary.yaml: ["binary"]
not_utf8.yaml: ["UTF-8"]
