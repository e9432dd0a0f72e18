{% import "matlab/macros.tera" as m -%}
{{ m::banner(spec=spec, name=name, command=command) }}

function s = {{ name }}_of_reset()
%{{ name | upper }}_OF_RESET  The zero state of the discretized output-feedback controller.
s = struct();
s.xc = zeros({% if output_feedback %}{{ output_feedback.order }}{% else %}0{% endif %}, 1);
end
