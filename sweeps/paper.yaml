# The paper's simulation protocol as one matrix (docs/sweeps.md#the-papers-protocol):
#   noiseless: the three greenhouses' default suites (20/20/10/10 tasks per category), the
#              ground-truth map, the robot-centric map for local navigation, zero-shot;
#   noisy:     the complex polyculture on its noisy map, seven tasks per category, zero- and
#              few-shot, both local-navigation modes (polar actions and the robot-centric map).
# The scripted expert runs every cell's tasks beside the model, in the paper's human operators'
# place (and gives SPL its reference).
#
# The model under test is a placeholder: replace the entry below with yours, or keep the file and
# pass `--models '[{label: NAME, model: MODEL, base_url: URL, api_key_env: VAR}]'`. Look before
# you spend: `horti-bench sweep sweeps/paper.yaml --dry-run` estimates calls, tokens and cost.
name: paper
models:
  - label: gpt-4.1
    model: gpt-4.1
    base_url: https://api.openai.com/v1
    api_key_env: OPENAI_API_KEY
baselines: [expert]
max_cost_usd: 150     # the whole sweep's model spend, at the price table's prices
jobs: 4               # episodes at a time (the model's requests are limited per endpoint besides)
studies:
  - name: noiseless
    envs: [complex_poly, simple_poly, mono]
    maps: [gt]
    modes: [robot_centric]
    prompts: [zero_shot]
  - name: noisy
    envs: [complex_poly]
    episodes_per_category: 7
    maps: [noisy]
    modes: [polar, robot_centric]
    prompts: [zero_shot, few_shot]
