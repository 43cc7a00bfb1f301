# Parameters of lgpf_pattern_synth's synth_node (ros2 run lgpf_pattern_synth synth_node --ros-args --params-file config/synth.yaml)
synth_node:
  ros__parameters:
    backend: builtin              # builtin (offline shapes, letters, digits, words) or openai (any OpenAI-compatible server)
    base_url: http://127.0.0.1:8080/v1   # chat-completions server up to /v1 (lgpf-llm-serve listens here)
    model: gpt-4o-mini            # model name sent to the server
    api_key_env: OPENAI_API_KEY   # environment variable holding the key; unset = no key (local servers)
    temperature: 0.2
    timeout: 60.0                 # seconds per LLM request
    structured: auto              # auto (llama.cpp grammar; on HTTP 400, e.g. OpenAI, the JSON schema; then plain), json_schema, grammar, or none
    llm_mode: coordinates         # coordinates (the LLM lists box centres, the paper) or program (a shape program)
    max_tokens: 0                 # cap on the reply length; 0 = the server's default
    robots: 20                    # K: goals per shape
    half_width: 3.0               # arena half-width, world units
    radius: 0.15                  # robot radius R; goals are >= 3R apart
    completion_threshold: 0.95    # a chain moves on when /lgpf/completion stays >= this ...
    hold_time: 1.0                # ... for this many seconds
