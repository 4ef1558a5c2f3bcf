/* indirectplastic.sl - plastic (diffuse plus a separately coloured highlight) whose diffuse
 * part is lit by its lights and by one bounce of diffuse light from the scene
 * (indirectdiffuse(): the irradiance cache, or brute force when "maxerror" is 0), and by
 * caustics where its Attribute "photon" "causticmap" names a photon map.
 */

surface
indirectplastic(
    float Ka = 1;
    float Kd = 0.5;
    float Ks = 0.5;
    float roughness = 0.1;
    color specularcolor = 1;
    float samples = 256;
    float maxerror = -1)
{
    normal Nf = faceforward(normalize(N), I);
    vector V = -normalize(I);

    Oi = Os;
    Ci = Os * (Cs * (Ka * ambient() + Kd * (diffuse(Nf) + caustic(P, Nf) +
                     indirectdiffuse(P, Nf, samples, "maxerror", maxerror))) +
               specularcolor * Ks * specular(Nf, V, roughness));
}
