# The synth node (lgpf_pattern_synth synth_node). K and the arena: config/swarm.yaml (give both files:
# --params-file swarm.yaml --params-file synth.yaml); with neither, K is the running sim's or bridge's.
/**:
  ros__parameters:
    backend: builtin              # builtin (offline shapes, letters, digits, words) or openai (any OpenAI-compatible server)
    base_url: http://127.0.0.1:8080/v1   # chat-completions server up to /v1 (lgpf-llm-serve listens here)
    model: gpt-4o-mini            # model name sent to the server
    api_key_env: OPENAI_API_KEY   # environment variable holding the key; unset = no key (local servers)
    temperature: 0.2
    timeout: 60.0                 # seconds per LLM request
    structured: auto              # auto (llama.cpp grammar; on HTTP 400 or 422, e.g. OpenAI, the JSON schema; then plain; remembered per server), json_schema, grammar, or none
    llm_mode: coordinates         # coordinates (the LLM lists box centres, the paper) or program (a shape program)
    max_prompt_chars: 2000        # longest prompt accepted (a whole chain); a longer one is refused before any LLM request
    max_tokens: 0                 # cap on the reply length; 0 = derived (coordinates: 14 per box + 32; a program: 400)
    completion_threshold: 0.95    # a chain moves on when /lgpf/completion stays >= this ...
    hold_time: 1.0                # ... for this many seconds
    loss_timeout: 3.0             # s without a pose or velocity offset from a robot seen live: re-plan the shape for the live robots (0 = never), while the base hears the others
    heard_within: 1.0             # a robot is heard when its pose and offset both arrived within this many s; fewer than half heard = the base is deaf: no re-plan
    return_time: 2.0              # a lost robot counts again after this many s heard without a break (doubled per earlier loss of it, at most 60 s)
    replan_interval: 10.0         # s between re-plans at least (doubled per re-plan in the 60 s before, at most 8x); docs/DEPLOYMENT.md
