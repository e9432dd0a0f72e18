{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}
{{ m::dynamic_continuous(name=name, prefix="of", input="y", controller=output_feedback, what="output-feedback controller", nu=nu) }}
