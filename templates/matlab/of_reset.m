{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}
{{ m::dynamic_reset(name=name, prefix="of", controller=output_feedback, what="output-feedback controller") }}
