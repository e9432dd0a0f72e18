{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function u = {{ name }}_sf_control(x)
%{{ name | upper }}_SF_CONTROL  The state feedback u = K x.
u = zeros({{ nu }}, 1);
{%- if state_feedback %}
{{- m::body(r=state_feedback) }}
{%- endif %}
end
