/* paintedplastic.sl - plastic whose diffuse color is Cs modulated by a
 * texture map at (s,t). With no map given it shades like plastic.
 * Written from RISpec 3.2 Appendix A (A.2, "Painted plastic surface").
 */

surface
paintedplastic(
    float Ka = 1;
    float Kd = .5;
    float Ks = .5;
    float roughness = .1;
    color specularcolor = 1;
    string texturename = "")
{
    normal Nf = faceforward(normalize(N), I);
    vector V = -normalize(I);
    color Ct = Cs;

    if (texturename != "")
        Ct = Cs * color texture(texturename);

    Oi = Os;
    Ci = Os * (Ct * (Ka * ambient() + Kd * diffuse(Nf))
               + specularcolor * Ks * specular(Nf, V, roughness));
}
