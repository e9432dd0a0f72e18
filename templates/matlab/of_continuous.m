{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function [xc_dot, u] = {{ name }}_of_continuous(xc, y)
%{{ name | upper }}_OF_CONTINUOUS  The output-feedback controller in continuous time.
%   [xc_dot, u] = {{ name }}_of_continuous(xc, y): xc_dot = Ac xc + Bc y, u = Cc xc + Dc y.
y = y(:);
xc_dot = zeros({% if output_feedback %}{{ output_feedback.order }}{% else %}0{% endif %}, 1);
u = zeros({{ nu }}, 1);
{%- if output_feedback %}
{{- m::body(r=output_feedback.continuous) }}
{%- endif %}
end
