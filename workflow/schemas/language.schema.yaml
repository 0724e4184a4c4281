description: Language stage (paragraphs, summaries, split, hard set) (phygrasp.language; its settings.DEFAULTS are these defaults).
type: object
additionalProperties: false
properties:
  summary:
    type: object
    additionalProperties: false
    properties:
      backend: {type: string, enum: [rules, local, openai], default: rules, description: "rules = offline paper rules; local = HF causal LM; openai = any OpenAI-compatible endpoint"}
      max_new_tokens: {type: integer, minimum: 1, maximum: 4096, default: 160, description: "LLM backends: summary length limit in tokens"}
      unfaithful: {type: string, enum: [replace, keep, drop], default: replace, description: "a summary that fails the faithfulness check (phygrasp.language.faithfulness): replace = the rules summary instead; keep = as it is; drop = no summary, the instance leaves the dataset (split_instances); the status names the failed claims"}
      rules:
        type: object
        additionalProperties: false
        properties:
          density_ratio: {type: number, minimum: 1, default: 1.5, description: "densest/lightest part named when max/min density >= this"}
          friction_gap: {type: number, minimum: 0, default: 0.1, description: "highest/lowest friction part named when max - min >= this"}
          preference_ratio: {type: number, minimum: 1, default: 1.5, description: "grasp preference is clear when p_max >= ratio/n (avoided when p_min <= 1/(ratio n))"}
  local:
    type: object
    additionalProperties: false
    properties:
      model_path: {type: [string, "null"], default: null, description: "null = bundled SmolLM2-135M-Instruct GGUF; else a .gguf file, a folder with one, or a HF model folder"}
      batch_size: {type: integer, minimum: 1, default: 8, description: "prompts per left-padded generate() call (1 = bit-exact shard invariance)"}
      repetition_penalty: {type: number, exclusiveMinimum: 0, default: 1.0, description: "divides the logits of tokens the reply already holds (the reply's tokens only, not the prompt's, whose part and material names it must repeat); 1 = off"}
      no_repeat_ngram_size: {type: integer, minimum: 0, default: 4, description: "no n-gram of this many tokens twice in a reply (the reply's tokens only): breaks generation loops; 0 = off"}
      stop_at_paragraph_end: {type: boolean, default: true, description: "the reply ends at its first line break after some text (the prompt asks for one paragraph)"}
  openai:
    type: object
    additionalProperties: false
    properties:
      base_url: {type: string, default: "https://api.openai.com/v1", description: "POST {base_url}/chat/completions"}
      model: {type: string, default: gpt-3.5-turbo}
      api_key_env: {type: [string, "null"], default: OPENAI_API_KEY, description: "NAME of the env var holding the key (never the key); null/unset = no key sent"}
      auth_header: {type: string, enum: [authorization, api-key], default: authorization, description: "authorization = 'Bearer <key>'; api-key = Azure style"}
      temperature: {type: number, minimum: 0, maximum: 2, default: 0.0}
      concurrency: {type: integer, minimum: 1, maximum: 256, default: 4, description: "requests in flight at once"}
      timeout_s: {type: number, exclusiveMinimum: 0, default: 60.0, description: "per-request socket timeout"}
      max_retries: {type: integer, minimum: 0, default: 5, description: "retries on 429/5xx/timeout/connection errors"}
      backoff_s: {type: number, minimum: 0, default: 1.0, description: "wait before retry k = backoff_s * 2**k (or Retry-After), capped at 60 s"}
  split:
    type: object
    additionalProperties: false
    properties:
      by: {type: string, enum: [instance, object], default: instance, description: "instance = as the paper; object = all instances of an object share a split, objects stratified by category (phygrasp.language.splits), and the vision encoders pretrain on the training objects only"}
      train: {type: number, minimum: 0, maximum: 1, default: 0.70}
      val: {type: number, minimum: 0, maximum: 1, default: 0.05}
      test: {type: number, minimum: 0, maximum: 1, default: 0.25, description: "train + val + test must sum to 1 (checked by split_instances)"}
      max_test_per_object: {type: [integer, "null"], minimum: 1, default: null, description: "by object: at most this many instances of each test object are scored (a seeded subset); the rest get split 'test_spare', never trained on nor scored. The test set's power is in its objects, the simulation's cost in its instances. null = all"}
  hard_set:
    type: object
    additionalProperties: false
    properties:
      backend: {type: string, enum: [rules, local, openai], default: rules, description: "rules = five-cue physics score; local/openai = the paper's A/B/I don't know prompt"}
      fraction: {type: number, minimum: 0, maximum: 1, default: 0.25, description: "rules backend: hard set = top fraction of the test set by score (paper: 0.037)"}
      max_new_tokens: {type: integer, minimum: 1, default: 8, description: "LLM judge reply length"}
      common_materials:
        type: array
        items: {type: string}
        default: [aluminum, steel, copper, iron, brass, nylon, linen, leather, rubber, plywood, bamboo, ceramics, porcelain, cardboard, wood, plastic, glass, polyester]
        description: "rules backend: materials counted as common; any other material is 'uncommon' (cue 1)"
