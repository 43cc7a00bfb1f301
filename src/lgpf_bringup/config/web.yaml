# The live web view (ros2 run lgpf_sim web_view; lgpf-up --web; sim.launch.py web:=true).
# K and the arena come from swarm.yaml.
/**:
  ros__parameters:
    host: 127.0.0.1        # loopback: only this machine opens the page
    port: 8088             # the first port tried (8080 is lgpf-llm-serve's, the synth node's default base_url)
    port_tries: 10         # taken? the next one, up to 8097: a second swarm's view beside the first
    push_period: 0.2       # s between state updates pushed to each open page
    history_seconds: 600.0 # completion history in the chart
