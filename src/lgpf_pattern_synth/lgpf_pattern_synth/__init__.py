"""Text to goal coordinates for K robots: prompt template, LLM client, reply parser, resampling, built-in offline shapes, and the synth node."""
