# Model prices for the cost column of `horti-bench report`, in US dollars per million tokens.
# Edit or copy this file and pass it with --prices FILE; unknown keys are errors.
# version: the format version (1). as_of: when the prices were taken from the provider's list.
version: 1
as_of: "2025-10-01"
currency: USD
models:
  gpt-4.1:
    input_per_mtok: 2.00
    output_per_mtok: 8.00
  gpt-4.1-mini:
    input_per_mtok: 0.40
    output_per_mtok: 1.60
  gpt-4.1-nano:
    input_per_mtok: 0.10
    output_per_mtok: 0.40
  gpt-4o:
    input_per_mtok: 2.50
    output_per_mtok: 10.00
  gpt-4o-mini:
    input_per_mtok: 0.15
    output_per_mtok: 0.60
