# An example sweep that runs offline (docs/sweeps.md): the scripted expert behind a mock
# OpenAI-compatible endpoint, which the sweep starts itself on 127.0.0.1, under two prompt packs,
# and the random agent as a baseline, on the monoculture's first two single-target tasks.
#   horti-bench sweep sweeps/example.yaml --dry-run     # what it would run, and what it costs
#   horti-bench sweep sweeps/example.yaml --db example.sqlite
name: example
envs: [mono]
categories: [0]          # task categories (0..3); default: all
episodes: 2              # the first 2 selected tasks of each env's default suite
prompts: [zero_shot, few_shot]
models:
  # A mock model: the expert plays the model; it costs nothing unless the price table names it.
  - {label: expert, mock: {policy: expert}}
baselines: [random]      # agents without a model, run on the same tasks
jobs: 2                  # episodes at a time, across cells
