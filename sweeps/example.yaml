# An example sweep that runs offline (docs/sweeps.md): two mock models, which the sweep serves
# itself on 127.0.0.1, under two prompt packs, on the monoculture's first two single-target tasks.
#   horti-bench sweep sweeps/example.yaml --dry-run     # what it would run, and what it costs
#   horti-bench sweep sweeps/example.yaml --db example.sqlite
name: example
envs: [mono]
categories: [0]          # task categories (0..3); default: all
episodes: 2              # the first 2 selected tasks of each env's default suite
prompts: [zero_shot, few_shot]
models:
  # The scripted expert behind an OpenAI-compatible endpoint: a model that makes no mistakes.
  - {label: expert, mock: {policy: expert}}
  # The same with seeded flaws (docs/vlm.md#mock-models-of-known-skill): half of its photos are
  # aimed at a wrong target, and a fifth of its calls repeat the previous one.
  - {label: flawed, mock: {policy: expert, flaws: "wrong_target=0.5,repeat=0.2", seed: 1}}
jobs: 2                  # episodes at a time, across cells
