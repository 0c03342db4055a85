# Uses the example third-party plugin (pip install -e examples/gbc-example-plugin).
version: 1
stages:
  segmenter:
    plugin: slabs
    params: {count: 3}
