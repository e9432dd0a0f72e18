{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function [s, u] = {{ name }}_of_step(s, y)
%{{ name | upper }}_OF_STEP  One sample of the output-feedback controller, discretized by Tustin.
%   [s, u] = {{ name }}_of_step(s, y): u = Cd w + Dd y, then w <- Ad w + Bd y, with w = s.xc
%   and the sample time {% if output_feedback %}{{ output_feedback.sample_time }}{% endif %} s.
xc = s.xc;
y = y(:);
u = zeros({{ nu }}, 1);
xc_next = zeros({% if output_feedback %}{{ output_feedback.order }}{% else %}0{% endif %}, 1);
{%- if output_feedback %}
{{- m::body(r=output_feedback.discrete) }}
{%- endif %}
s.xc = xc_next;
end
