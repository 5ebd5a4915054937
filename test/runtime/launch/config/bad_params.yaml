rate_hz: 5
seed: many
